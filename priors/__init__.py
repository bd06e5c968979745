"""Foundation priors (policy, value, success); land with their own issue."""

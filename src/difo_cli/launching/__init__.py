"""Many runs at once: jobs in processes or on Ray, and sweeps of recipes × seeds."""

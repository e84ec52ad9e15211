"""The paper: reference solvers of its three-mass equations, its criteria and its table."""

"""Navigation-side Python: demos and the closed-loop evaluation over the C++ core."""

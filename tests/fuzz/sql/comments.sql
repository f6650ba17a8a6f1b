-- a comment
/* and another */ SELECT 1; -- trailing

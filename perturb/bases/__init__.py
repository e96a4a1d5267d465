"""Modal bases of the leading operator: :mod:`.finite` (n oscillators), :mod:`.dirichlet` (strings)."""

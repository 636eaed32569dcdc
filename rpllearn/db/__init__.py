"""The episode database (DuckDB)."""

"""Planning layer: goal sets and risk, decision procedures (no pydrake)."""

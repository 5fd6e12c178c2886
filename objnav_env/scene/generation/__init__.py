"""The seeded apartment generator: settings, floor plans, furniture placement, priors, appearance."""

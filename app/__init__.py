"""Furitsuke's Qt editor. Imports Qt only inside its modules, never here."""

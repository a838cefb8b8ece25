"""Procedural object families: seeded shapes nobody modelled, named `procedural:<family>:<seed>`."""

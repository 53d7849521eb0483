"""Tests of the CPU references in chiaroscuro.reference that have no technique folder of their own."""

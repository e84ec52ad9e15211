"""Campaigns: many shakes over record suites and intensities, journalled, fitted to fragilities."""

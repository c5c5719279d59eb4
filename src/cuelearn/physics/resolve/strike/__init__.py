"""Cue-strike (stick-ball) models."""

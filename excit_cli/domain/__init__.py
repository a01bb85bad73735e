"""The domain types every layer shares, at the bottom: joint limits and robot logs (SI)."""

"""Decay analyzer: closed-form theory, design rules, backbone extraction, MCAP recording."""

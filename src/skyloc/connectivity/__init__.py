"""skyloc.connectivity"""

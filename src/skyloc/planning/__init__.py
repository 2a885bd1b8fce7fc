"""skyloc.planning"""

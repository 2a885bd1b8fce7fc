"""skyloc.mission"""

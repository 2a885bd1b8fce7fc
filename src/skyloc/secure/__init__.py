"""skyloc.secure"""

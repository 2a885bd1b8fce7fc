"""skyloc.io"""

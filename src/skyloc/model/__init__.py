"""skyloc.model"""

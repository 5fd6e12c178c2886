"""The episode dataset: episode files, the scene library, goal distance fields, checks of
episodes against their scenes, and Habitat's ObjectNav-v1 format.
"""

"""engines/vi"""

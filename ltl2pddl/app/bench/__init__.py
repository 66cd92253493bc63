"""app/bench"""

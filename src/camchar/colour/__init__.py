"""camchar.colour"""

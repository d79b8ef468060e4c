"""camchar.atmosphere"""

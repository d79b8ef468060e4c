"""camchar.pose"""

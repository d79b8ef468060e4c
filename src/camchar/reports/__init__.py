"""camchar.reports"""

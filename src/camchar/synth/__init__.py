"""camchar.synth"""

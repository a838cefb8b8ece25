"""maris_vision.datasets"""

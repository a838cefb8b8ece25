"""maris_vision.perception"""

"""maris_vision.sim"""

"""maris_vision.control"""

"""maris_vision.render"""

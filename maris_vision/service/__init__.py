"""maris_vision.service"""

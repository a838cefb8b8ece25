"""maris_vision.calib"""

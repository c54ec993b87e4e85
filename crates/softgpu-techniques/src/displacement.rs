//! True displacement P' = P + h N against bump mapping of the same height field, and bump distortion under scale and stretched parametrization.

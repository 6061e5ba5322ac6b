//! Click-cycling, the trackball drag and the marquee.

//! Plane geometry: point in polygon (Hormann & Agathos 2001), orientation,
//! convexity (eq. 21), perimeter, distances.

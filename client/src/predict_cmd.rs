//! `pursuit predict`: observed points in (CSV), predicted points out (CSV).

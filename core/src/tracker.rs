//! One control tick (Fig. 8, tracking part).

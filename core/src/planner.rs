//! Region division (eq. 11), feasibility (eqs. 21-22) and the optimized path (Fig. 6).

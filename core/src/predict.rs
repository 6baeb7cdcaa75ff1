//! Path prediction (eqs. 14-20) and the SSI metric (eq. 31).

//! Reproduction of Simulation 4.1 (Fig. 9, Table 3): path prediction.

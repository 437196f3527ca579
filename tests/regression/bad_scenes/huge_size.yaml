# 100000^3 cells would need about 1.5e17 bytes: refused before allocating.
fluid: {model: lbm_d3q19, nx: 100000, ny: 100000, nz: 100000}

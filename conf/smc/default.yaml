# Sliding surface sigma = sum a_i e_i (one a_i per state, surface polynomial Hurwitz) and the
# nominal reaching rate mu_hat (paper eq. 5-7). The paper's example: a = [1, 1], mu_hat = 1.
surface: [1.0, 1.0]
mu: 1.0
# Reaching rate of the oracle SMC designed on the true plant (scripts/evaluate.py controller=oracle).
oracle_eta: 1.0

description: >
  The paper's comparison under the flagship's reading (proposed.yaml): the "conventional
  adaptive control which merely deals with dynamic uncertainties" read as the proposed slave
  law without its dead-zone compensation: eta = 0 (phi_hat frozen at 1 / m_hat(0), eq. 22)
  and K_s* = 0 (no robust term); everything else as proposed.yaml. printed/conventional.yaml
  has the Slotine-Li reading (paper-notes 6).
extends: proposed.yaml
blocks:
  slave_ctrl: {params: {eta: 0.0, K_s_star: 0.0}}

# Turbid coastal water (Jerlov 5C-7C): green to yellow-green, blue absorbed by dissolved
# organic matter faster than red.
#
# Wideband camera-channel coefficients (R ~ 600 nm, G ~ 530 nm, B ~ 470 nm), rounded, from
# Jerlov's Kd per type and Solonenko & Mobley (2015) IOPs; particle scattering is large here, so
# beta_D ~ 1.5-2 x Kd (see clear.yaml for the reasoning and sources).
name: turbid
jerlov_types: [5C, 6C, 7C]
sources:
  - "Jerlov, N. G. (1976). Marine Optics. Elsevier Oceanography Series 14."
  - "Solonenko, M. G. & Mobley, C. D. (2015). Inherent optical properties of Jerlov water types. Applied Optics 54(17), 5392-5401."
  - "Akkaynak, D., Treibitz, T., Shlesinger, T., Loya, Y., Tamir, R. & Iluz, D. (2017). What is the space of attenuation coefficients in underwater computer vision? CVPR 2017."
  - "Akkaynak, D. & Treibitz, T. (2018). A revised underwater image formation model. CVPR 2018."
  - "Akkaynak, D. & Treibitz, T. (2019). Sea-thru: A method for removing water from underwater images. CVPR 2019."
  - "Alldredge, A. L. & Silver, M. W. (1988). Characteristics, dynamics and significance of marine snow. Progress in Oceanography 20, 41-82."
beta_D:
  low: [0.65, 0.45, 0.70]
  high: [1.05, 0.80, 1.35]
beta_B:
  low: [0.60, 0.45, 0.65]
  high: [0.95, 0.80, 1.20]
# Veiling light, linear RGB 0..1: green to yellow-green.
B_inf:
  low: [0.04, 0.12, 0.04]
  high: [0.10, 0.25, 0.10]
forward_scatter: [0.15, 0.35]
marine_snow_density: [200, 600]

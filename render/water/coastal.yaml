# Coastal water (Jerlov 1C-3C): blue-green, attenuation minimum shifts from blue to green.
#
# Wideband camera-channel coefficients (R ~ 600 nm, G ~ 530 nm, B ~ 470 nm), rounded, from
# Jerlov's Kd per type and Solonenko & Mobley (2015) IOPs; beta_D ~ 1.3-1.5 x Kd for the
# scattering share of the beam attenuation (see clear.yaml for the reasoning and sources).
name: coastal
jerlov_types: [1C, 2C, 3C]
sources:
  - "Jerlov, N. G. (1976). Marine Optics. Elsevier Oceanography Series 14."
  - "Solonenko, M. G. & Mobley, C. D. (2015). Inherent optical properties of Jerlov water types. Applied Optics 54(17), 5392-5401."
  - "Akkaynak, D., Treibitz, T., Shlesinger, T., Loya, Y., Tamir, R. & Iluz, D. (2017). What is the space of attenuation coefficients in underwater computer vision? CVPR 2017."
  - "Akkaynak, D. & Treibitz, T. (2018). A revised underwater image formation model. CVPR 2018."
  - "Akkaynak, D. & Treibitz, T. (2019). Sea-thru: A method for removing water from underwater images. CVPR 2019."
  - "Alldredge, A. L. & Silver, M. W. (1988). Characteristics, dynamics and significance of marine snow. Progress in Oceanography 20, 41-82."
beta_D:
  low: [0.40, 0.18, 0.24]
  high: [0.55, 0.30, 0.48]
beta_B:
  low: [0.35, 0.20, 0.25]
  high: [0.50, 0.34, 0.45]
# Veiling light, linear RGB 0..1: cyan-green.
B_inf:
  low: [0.010, 0.10, 0.09]
  high: [0.040, 0.22, 0.20]
forward_scatter: [0.06, 0.15]
marine_snow_density: [50, 200]

# Extremely turbid coastal water (Jerlov 9C): harbours, estuaries, resuspended sediment;
# visibility of about a metre.
#
# Wideband camera-channel coefficients (R ~ 600 nm, G ~ 530 nm, B ~ 470 nm), rounded, from
# Jerlov's Kd for 9C and Solonenko & Mobley (2015) IOPs; scattering dominates the beam
# attenuation, so beta_D ~ 2 x Kd (see clear.yaml for the reasoning and sources). One Jerlov
# type: the range spans the particle load within it.
name: extreme
jerlov_types: [9C]
sources:
  - "Jerlov, N. G. (1976). Marine Optics. Elsevier Oceanography Series 14."
  - "Solonenko, M. G. & Mobley, C. D. (2015). Inherent optical properties of Jerlov water types. Applied Optics 54(17), 5392-5401."
  - "Akkaynak, D., Treibitz, T., Shlesinger, T., Loya, Y., Tamir, R. & Iluz, D. (2017). What is the space of attenuation coefficients in underwater computer vision? CVPR 2017."
  - "Akkaynak, D. & Treibitz, T. (2018). A revised underwater image formation model. CVPR 2018."
  - "Akkaynak, D. & Treibitz, T. (2019). Sea-thru: A method for removing water from underwater images. CVPR 2019."
  - "Alldredge, A. L. & Silver, M. W. (1988). Characteristics, dynamics and significance of marine snow. Progress in Oceanography 20, 41-82."
beta_D:
  low: [1.50, 1.40, 2.00]
  high: [2.00, 1.90, 2.50]
beta_B:
  low: [1.40, 1.40, 1.80]
  high: [1.90, 1.90, 2.40]
# Veiling light, linear RGB 0..1: yellow-green to brown.
B_inf:
  low: [0.07, 0.12, 0.02]
  high: [0.15, 0.24, 0.06]
forward_scatter: [0.35, 0.60]
marine_snow_density: [500, 1500]

# Clear oceanic water (Jerlov I-II): blue water, red lost within a few metres.
#
# Values are wideband camera-channel coefficients (R ~ 600 nm, G ~ 530 nm, B ~ 470 nm), rounded.
# They start from Jerlov's diffuse attenuation Kd per type and the inherent optical properties of
# Solonenko & Mobley (2015); the direct signal attenuates with the beam attenuation c = a + b, so
# beta_D sits above Kd by the scattering share, small in oceanic water. Akkaynak et al. (2017)
# show the camera-space spread of these coefficients; Akkaynak & Treibitz (2018) why beta_D and
# beta_B differ (beta_B follows the veiling-light spectrum).
name: clear
jerlov_types: [I, IA, IB, II]
sources:
  - "Jerlov, N. G. (1976). Marine Optics. Elsevier Oceanography Series 14."
  - "Solonenko, M. G. & Mobley, C. D. (2015). Inherent optical properties of Jerlov water types. Applied Optics 54(17), 5392-5401."
  - "Akkaynak, D., Treibitz, T., Shlesinger, T., Loya, Y., Tamir, R. & Iluz, D. (2017). What is the space of attenuation coefficients in underwater computer vision? CVPR 2017."
  - "Akkaynak, D. & Treibitz, T. (2018). A revised underwater image formation model. CVPR 2018."
  - "Akkaynak, D. & Treibitz, T. (2019). Sea-thru: A method for removing water from underwater images. CVPR 2019."
  - "Alldredge, A. L. & Silver, M. W. (1988). Characteristics, dynamics and significance of marine snow. Progress in Oceanography 20, 41-82."
# Per-channel ranges, [R, G, B], 1/m: sampled uniformly between the bounding Jerlov types.
beta_D:
  low: [0.30, 0.050, 0.030]
  high: [0.45, 0.110, 0.080]
beta_B:
  low: [0.25, 0.070, 0.050]
  high: [0.40, 0.140, 0.110]
# Veiling light, linear RGB 0..1: deep blue.
B_inf:
  low: [0.002, 0.04, 0.12]
  high: [0.015, 0.10, 0.28]
# Fraction of the direct signal spread by small-angle scattering, per metre of range (1/m).
forward_scatter: [0.02, 0.06]
# Rendered marine-snow particles (>= 0.5 mm aggregates) per m^3; the low end of in-situ
# abundances (0.1-100 per litre, Alldredge & Silver 1988), as only particles near the lamps stand out.
marine_snow_density: [10, 50]

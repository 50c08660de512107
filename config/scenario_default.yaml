# Remote-sensing scenario (attitude paper, sections V.B / VI.B): one satellite passing over a dense
# cluster of six flood-prone urban regions in the Ganges-Brahmaputra basin. See docs/scenario.md.
name: ganges-brahmaputra-6
orbit:
  altitude_m: 710000.0          # circular, paper's setting
  inclination_deg: 98.5         # Sun-synchronous at 710 km (J2: 98.2 deg exactly; paper uses 98.5)
  j2: false                     # Kepler; true adds the secular J2 drift of node and argument of latitude
  pass_over:                    # RAAN and phase are chosen so the ground track passes over this point
    lat_deg: 24.6               # (between Patna/Kolkata and Dhaka/Sylhet) ...
    lon_deg: 88.2
    t_s: 300.0                  # ... at the middle of the window
    descending: true            # daytime descending pass (north -> south)
gmst0_deg: 0.0                  # Greenwich sidereal angle at t = 0 (only fixes the RAAN's meaning)
window:
  horizon_s: 600.0              # 10-minute window = fixed final time of the pointing problem
  K: 601                        # 1-s nodes
grid:
  n: 11                         # 11 x 11 ground points per region
  spacing_m: 8000.0             # 8 km between neighbours (paper: "adjacent grid point 8 km away")
  alignment: track              # grid rows along the local ground track (or: north)
access:
  min_elevation_deg: 15.0       # GP sees the satellite at least this high above its horizon
  max_off_nadir_deg: 60.0       # satellite looks at most this far from nadir
regions:                        # grid centres, geodetic WGS-84
  - {name: kathmandu, country: NP, lat_deg: 27.7172, lon_deg: 85.3240, note: "Bagmati flash floods"}
  - {name: guwahati, country: IN, lat_deg: 26.1445, lon_deg: 91.7362, note: "Brahmaputra floods"}
  - {name: patna, country: IN, lat_deg: 25.5941, lon_deg: 85.1376, note: "Ganges floods"}
  - {name: sylhet, country: BD, lat_deg: 24.8949, lon_deg: 91.8687, note: "Surma flash floods"}
  - {name: dhaka, country: BD, lat_deg: 23.8103, lon_deg: 90.4125, note: "monsoon flooding"}
  - {name: kolkata, country: IN, lat_deg: 22.5726, lon_deg: 88.3639, note: "Hooghly floods, cyclones"}

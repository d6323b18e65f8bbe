# Standard speed bumps, modelled as half-sines of the given chord (SPEC sec. 4).
# Circular bumps of the Peruvian transport ministry: expected speed -> radius, chord and
# crossing speed; the height is the circle's sagitta R - sqrt(R^2 - (c/2)^2) (~0.10 m),
# computed by suspension_sim.road.bumps.standard_bumps().
# Categories A-C of the street-sweeper study: height x chord, crossed at 5/10/15 km/h.
/**:
  ros__parameters:
    bumps:
      peru_25kph: {radius_m: 15.0, chord_m: 3.5, crossing_speed_kph: 10.0}
      peru_30kph: {radius_m: 20.0, chord_m: 4.0, crossing_speed_kph: 15.0}
      peru_35kph: {radius_m: 31.0, chord_m: 5.0, crossing_speed_kph: 20.0}
      peru_40kph: {radius_m: 53.0, chord_m: 6.5, crossing_speed_kph: 25.0}
      peru_45kph: {radius_m: 80.0, chord_m: 8.0, crossing_speed_kph: 30.0}
      peru_50kph: {radius_m: 113.0, chord_m: 9.5, crossing_speed_kph: 35.0}
      sweeper_a: {height_m: 0.100, chord_m: 3.5}
      sweeper_b: {height_m: 0.100, chord_m: 4.0}
      sweeper_c: {height_m: 0.100, chord_m: 5.0}

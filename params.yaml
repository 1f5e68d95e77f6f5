babble:
  seed: 0
  samples: 4000          # stereo samples (16.7 min simulated at 4 Hz)
  sample_rate: 4.0       # Hz, as the paper's dataset (7380 samples in ~30 min)
  control_rate: 40.0     # Hz, velocity command updates
  physics_rate: 240.0    # Hz
  cycle_length: 1.5      # s, one half sine of each joint's velocity: w = 1 / (2 cycle_length)
  u_max: 20.0            # deg/s, a_j ~ U(-u_max, u_max) per joint per cycle
  joint_limits:          # deg, babbling range: commands are clipped to it
    shoulder_pitch: [-60.0, -15.0]
    shoulder_roll: [15.0, 55.0]
    shoulder_yaw: [-15.0, 35.0]
    elbow: [25.0, 85.0]
  eye_tilt: 25.0         # deg down from the head's gaze
  eye_version: 15.0      # deg to the robot's right
  near_plane: 0.05       # m, past the head shell
  far_plane: 3.0         # m
  keyboard_position: [-0.30, 0.20, -0.02]  # m, world, centre of the key tops
  touch_threshold: 0.01  # on the mean of the 60 taxel activations
  image_format: png      # png or jpeg
  jpeg_quality: 90
  parallel_render: false # true: right eye in a second process

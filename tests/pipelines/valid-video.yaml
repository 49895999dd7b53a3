# Two image views of different sizes and rates for the episode video
# (tests/test_video.cpp): frames on a 10 Hz grid of sim time.
amflow: 2
plugins: [testkit]
clock: { duration: 2.0 }
nodes:
  dark: { type: image_source, rate: 10, params: { width: 16, height: 12, value: 40 } }
  bright: { type: image_source, rate: 5, params: { width: 12, height: 12, value: 200 } }
video: { views: [dark.image, bright.image], fps: 10, height: 64 }

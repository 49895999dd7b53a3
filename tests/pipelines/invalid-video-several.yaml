# Several errors of a `video:` section: every one is reported at once
# (tests/test_video.cpp checks them all).
# expect-error: invalid-video-several.yaml:12:3 video.fsp: unknown key 'fsp'
amflow: 2
plugins: [testkit]
clock: { duration: 2.0 }
nodes:
  src: { type: counter, rate: 10 }
  cam: { type: image_source, rate: 10 }
video:
  views: [cam.imag, src.out, camera]
  fsp: 20
  height: 65
  status: cam.image

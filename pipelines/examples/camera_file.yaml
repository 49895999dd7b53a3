# A video file played through the camera driver (camera_opencv), as the
# policy would see it: centre-cropped to 96x96 RGB at 10 Hz. The clip is
# ffmpeg's test pattern, 320x240 at 10 fps for 3 s, made with
#   ffmpeg -f lavfi -i testsrc=size=320x240:rate=10 -t 3 -c:v libx264 \
#     -pix_fmt yuv420p -crf 28 pipelines/examples/media/testsrc_320x240_10fps.mp4
# Give `source` a device (/dev/video0) for a UVC camera (and run it in
# realtime mode), or another file; docs/ros.md, "Camera driver".
#   amflow run pipelines/examples/camera_file.yaml --video
#   amflow run pipelines/examples/camera_file.yaml --set nodes.camera.params.loop=true
amflow: 2
name: camera_file
description: a video file through the camera node, cropped and resized to the policy's 96x96 input
plugins: [camera_opencv]
clock: { mode: sim, duration: 4.0, seed: 1 }
nodes:
  camera:
    type: camera
    rate: 10
    params: { source: media/testsrc_320x240_10fps.mp4, width: 96, height: 96, crop: center }
record: [camera.image, camera.frame_age]
video:
  views: [camera.image]
  fps: 10
  height: 288

# The outdoor LIO flight (lio_outdoor_flight.yaml) with the LIO's map saved
# as a binary PCD file: lio_estimator publishes its map (world frame) every
# map_period, pcd_writer keeps the latest and writes it when the run stops
# (and every 10 s before, so a crashed run keeps the last one). Needs the
# pcl_io plugin (PCL: apt install libpcl-dev).
#   amflow run pipelines/lio_outdoor_map.yaml
#   pcl_viewer lio_outdoor_map.pcd
# The file is relative to the working folder: `--set vars.map_file=PATH`
# puts it elsewhere (docs/estimation.md, "Saving the map").
amflow: 2
include: lio_outdoor_flight.yaml
name: lio_outdoor_map
description: LIO on the 2-minute outdoor flight, its map saved as PCD
plugins: [pcl_io]
vars: { map_file: lio_outdoor_map.pcd }
nodes:
  lio:
    params: { map_period: 1.0 }
  map:
    type: pcd_writer
    inputs: { cloud: lio.map }
    params: { file: "${map_file}", save_period: 10.0 }

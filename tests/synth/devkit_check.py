# Reads a covernet synth dataroot with the official nuScenes devkit (d9de17a): a manual
# check, not part of ctest (a fresh clone has no devkit). See docs/synth.md.
#   covernet synth --out /tmp/synth --scenes 20 --seed 1     (4 maps: the script needs 4)
#   PYTHONPATH=<devkit>/python-sdk:../shared/tools/devkit/shims /usr/bin/python3 \
#       tests/synth/devkit_check.py /tmp/synth /tmp/synth_devkit
# The devkit's NuScenesMap accepts only the four real map names, so the script links the
# tables and our maps into a scratch dataroot (argv[2]) under those names.
import json, os, sys, shutil, math
src = os.path.abspath(sys.argv[1]); root = os.path.abspath(sys.argv[2]) + '/root'
shutil.rmtree(root, ignore_errors=True)
os.makedirs(root + '/v1.0-synth'); os.makedirs(root + '/maps/expansion'); os.makedirs(root + '/maps/prediction')
real = ['boston-seaport', 'singapore-onenorth', 'singapore-hollandvillage', 'singapore-queenstown']
ren = {'synth-city-%d' % i: real[i] for i in range(4)}
for f in os.listdir(src + '/v1.0-synth'):
    if f != 'log.json': os.symlink(src + '/v1.0-synth/' + f, root + '/v1.0-synth/' + f)
logs = json.load(open(src + '/v1.0-synth/log.json'))
for l in logs: l['location'] = ren[l['location']]
json.dump(logs, open(root + '/v1.0-synth/log.json', 'w'))
for k, v in ren.items(): os.symlink(src + '/maps/expansion/%s.json' % k, root + '/maps/expansion/%s.json' % v)
for f in os.listdir(src + '/maps'):
    if f.endswith('.png'): os.symlink(src + '/maps/' + f, root + '/maps/' + f)
from nuscenes import NuScenes
from nuscenes.prediction import PredictHelper
from nuscenes.map_expansion.map_api import NuScenesMap
from nuscenes.map_expansion import arcline_path_utils
nusc = NuScenes('v1.0-synth', root, verbose=False)
helper = PredictHelper(nusc)
pred = json.load(open(src + '/maps/prediction/prediction_scenes.json'))
tokens = [t for v in pred.values() for t in v]
print('tokens', len(tokens))
bad = 0; maxacc = 0; maxhcr = 0
for t in tokens[::7]:
    i, s = t.split('_')
    fut = helper.get_future_for_agent(i, s, 6, in_agent_frame=True)
    past = helper.get_past_for_agent(i, s, 2, in_agent_frame=True)
    v = helper.get_velocity_for_agent(i, s); a = helper.get_acceleration_for_agent(i, s); h = helper.get_heading_change_rate_for_agent(i, s)
    if fut.shape != (12, 2) or len(past) < 1 or math.isnan(v): bad += 1
    if not math.isnan(a): maxacc = max(maxacc, abs(a))
    if not math.isnan(h): maxhcr = max(maxhcr, abs(h))
print('helper: checked', len(tokens[::7]), 'bad', bad, 'max|acc|', round(maxacc, 2), 'max|yaw rate|', round(maxhcr, 2))
assert bad == 0 and maxacc < 8.0, 'devkit helper quantities out of bounds'
for name in real:
    m = NuScenesMap(root, name)
    lanes = m.lane + m.lane_connector
    off = 0; n = 0
    for lane in lanes:
        poses = arcline_path_utils.discretize_lane(m.arcline_path_3[lane['token']], 1.0)
        for (x, y, yaw) in poses[::3]:
            n += 1
            if not m.layers_on_point(x, y)['drivable_area']: off += 1
    print(name, 'lanes', len(m.lane), 'connectors', len(m.lane_connector), 'centerline points off drivable', off, 'of', n)
    assert off == 0 and n > 0, 'lane centerlines off the drivable area'
from nuscenes.prediction.input_representation.static_layers import StaticLayerRasterizer
from nuscenes.prediction.input_representation.agents import AgentBoxesWithFadedHistory
from nuscenes.prediction.input_representation.interface import InputRepresentation
from nuscenes.prediction.input_representation.combinators import Rasterizer
import cv2
rep = InputRepresentation(StaticLayerRasterizer(helper), AgentBoxesWithFadedHistory(helper, seconds_of_history=1), Rasterizer())
for k, t in enumerate([tokens[5], tokens[len(tokens)//2]]):
    img = rep.make_input_representation(*t.split('_'))
    cv2.imwrite(os.path.dirname(root) + '/raster%d.png' % k, img[:, :, ::-1])
print('rasters ok', img.shape)

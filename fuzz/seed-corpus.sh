#!/usr/bin/env bash
# Writes the seed corpora the fuzz targets start from, into fuzz/corpus/
# (gitignored: seeds and everything the fuzzer finds stay out of git).
#   bvh:  two small valid BVH files written here.
#   gltf: the .glb files of the project's shared data folder, copied (pass
#         its path as $1; default ../../shared/data, i.e. beside the repo).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
data="${1:-$here/../../shared/data}"
mkdir -p "$here/corpus/bvh" "$here/corpus/gltf"

cat > "$here/corpus/bvh/walk.bvh" <<'BVH'
HIERARCHY
ROOT Hips
{
	OFFSET 0.00 90.00 0.00
	CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
	JOINT LeftUpLeg
	{
		OFFSET 10.0 -5.0 0.0
		CHANNELS 3 Zrotation Xrotation Yrotation
		JOINT LeftLeg
		{
			OFFSET 0.0 -40.0 0.0
			CHANNELS 3 Xrotation Yrotation Zrotation
			End Site
			{
				OFFSET 0.0 -40.0 5.0
			}
		}
	}
	JOINT Spine
	{
		OFFSET 0.0 10.0 0.0
		CHANNELS 3 Yrotation Xrotation Zrotation
		End Site
		{
			OFFSET 0.0 30.0 0.0
		}
	}
}
MOTION
Frames: 3
Frame Time: 0.0333333
0.0 90.0 0.0 0.0 0.0 0.0 10.5 -3.25 0.0 20.0 0.0 0.0 1.0 2.0 3.0
1.5 90.5 2.0 1.0 -2.0 3.0 12.5 -3.0 0.5 25.0 0.5 0.0 1.5 2.5 3.5
3.0 91.0 4.0 2.0 -4.0 6.0 14.5 -2.75 1.0 30.0 1.0 0.0 2.0 3.0 4.0
BVH

# CRLF, two roots, a joint without channels, a partial channel set.
printf 'HIERARCHY\r\nROOT A\r\n{\r\n  OFFSET 0 0 0\r\n  CHANNELS 3 Xposition Zposition Yrotation\r\n  JOINT B\r\n  {\r\n    OFFSET 1 0 0\r\n    End Site\r\n    {\r\n      OFFSET 1 0 0\r\n    }\r\n  }\r\n}\r\nROOT C\r\n{\r\n  OFFSET 0 5 0\r\n  CHANNELS 1 Zrotation\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.5\r\n1 2 3 4\r\n5 6 7 8\r\n' \
    > "$here/corpus/bvh/two-roots.bvh"

if compgen -G "$data/*.glb" > /dev/null; then
    cp "$data"/*.glb "$here/corpus/gltf/"
    chmod u+w "$here"/corpus/gltf/*.glb
else
    echo "no .glb files in $data: the gltf corpus starts empty" >&2
fi
# compressed: the real meshopt and Draco streams and textures of the data
# folder's compressed files, each behind the header bytes that make the
# target wrap it the same way (see fuzz_targets/compressed.rs).
mkdir -p "$here/corpus/compressed"
python3 - "$data" "$here/corpus/compressed" <<'PY'
import json, struct, sys, glob, os
data, out = sys.argv[1], sys.argv[2]
def chunks(path):
    b = open(path, 'rb').read()
    jl = struct.unpack('<I', b[12:16])[0]
    return json.loads(b[20:20 + jl]), b[28 + jl:]
def pick(ok):
    return next(p for p in range(256) if ok(p))
modes = ["ATTRIBUTES", "TRIANGLES", "INDICES"]
n = 0
for path in sorted(glob.glob(os.path.join(data, '*.glb'))):
    j, bin = chunks(path)
    for v in j.get('bufferViews', []):
        e = v.get('extensions', {}).get('EXT_meshopt_compression')
        if e and e['byteStride'] % 4 == 0 and e['count'] < 65536:
            m = modes.index(e['mode'])
            p = pick(lambda p: p % 3 == 0 and (p >> 2) % 2 == 0 and (p >> 3) % 3 == m and (p >> 5) % 5 == 0)
            head = bytes([p, e['count'] & 255, e['count'] >> 8, e['byteStride'] // 4])
            s = bin[e.get('byteOffset', 0):e.get('byteOffset', 0) + e['byteLength']]
            open(os.path.join(out, 'meshopt-%d' % n), 'wb').write(head + s); n += 1
    for m in j.get('meshes', []):
        for pr in m['primitives']:
            d = pr.get('extensions', {}).get('KHR_draco_mesh_compression')
            if d:
                v = j['bufferViews'][d['bufferView']]
                count = j['accessors'][pr['attributes']['POSITION']]['count']
                s = bin[v.get('byteOffset', 0):v.get('byteOffset', 0) + v['byteLength']]
                head = bytes([1, count & 255, (count >> 8) & 255, 0])
                open(os.path.join(out, 'draco-%d' % n), 'wb').write(head + s); n += 1
    for i in j.get('images', []):
        if 'bufferView' in i and i.get('mimeType') in ('image/webp', 'image/ktx2', 'image/png'):
            k = ['image/png', 'image/webp', 'image/ktx2'].index(i['mimeType'])
            v = j['bufferViews'][i['bufferView']]
            s = bin[v.get('byteOffset', 0):v.get('byteOffset', 0) + v['byteLength']]
            p = pick(lambda p: p % 3 == 2 and (p >> 2) % 3 == k)
            open(os.path.join(out, 'image-%d' % n), 'wb').write(bytes([p, 0, 0, 0]) + s); n += 1
print('compressed seeds:', n)
PY
ls -l "$here/corpus/bvh" "$here/corpus/gltf"

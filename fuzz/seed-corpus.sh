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
ls -l "$here/corpus/bvh" "$here/corpus/gltf"

# config/paper/images.yaml shortened to its first 20 s through the file's own override mechanism (an include whose
# keys the including file replaces): the whole 300 s renders every frame and takes about 26 s of CPU and 930 MiB,
# too much for the test suite; 20 s exercises the same rendering, detection and output path.
include: ../../../config/paper/images.yaml
duration_s: 20

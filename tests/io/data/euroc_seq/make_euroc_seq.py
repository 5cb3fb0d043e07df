# Generates this folder's mav0/: a tiny made-up EuRoC sequence (CRLF like the originals) for tests/io. vicon0's
# marker poses are made from the ground truth's IMU poses and a made-up T_BS, so that the reader applying vicon0's
# sensor.yaml must give the ground truth back. Run: python3 make_euroc_seq.py
import math, os
root = os.path.dirname(os.path.abspath(__file__))
mav = os.path.join(root, 'mav0')
def qmul(a, b):
    w1,x1,y1,z1 = a; w2,x2,y2,z2 = b
    return (w1*w2-x1*x2-y1*y2-z1*z2, w1*x2+x1*w2+y1*z2-z1*y2, w1*y2-x1*z2+y1*w2+z1*x2, w1*z2+x1*y2-y1*x2+z1*w2)
def qaxis(ax, ang):
    n = math.sqrt(sum(a*a for a in ax)); s = math.sin(ang/2)
    return (math.cos(ang/2), ax[0]/n*s, ax[1]/n*s, ax[2]/n*s)
def qmat(q):
    w,x,y,z = q
    return [[1-2*(y*y+z*z), 2*(x*y-w*z), 2*(x*z+w*y)],
            [2*(x*y+w*z), 1-2*(x*x+z*z), 2*(y*z-w*x)],
            [2*(x*z-w*y), 2*(y*z+w*x), 1-2*(x*x+y*y)]]
def mv(M, v): return [sum(M[i][j]*v[j] for j in range(3)) for i in range(3)]
def mt(M): return [[M[j][i] for j in range(3)] for i in range(3)]
def write(path, lines):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, 'wb') as f:
        f.write(''.join(l + '\r\n' for l in lines).encode())
t0 = 1403715273262142976
# IMU: 6 rows at 200 Hz.
imu = ['#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]']
for k in range(6):
    imu.append('%d,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f' % (t0 + k*5000000, -0.002 + 0.001*k, 0.0175, 0.0775, 9.0875, 0.1308, -3.6938))
write(os.path.join(mav, 'imu0/data.csv'), imu)
ident = ['%YAML:1.0', 'sensor_type: imu', 'comment: VI-Sensor IMU (ADIS16448)', '', '# Sensor extrinsics wrt. the body-frame.',
         'T_BS:', '  cols: 4', '  rows: 4', '  data: [1.0, 0.0, 0.0, 0.0,', '         0.0, 1.0, 0.0, 0.0,',
         '         0.0, 0.0, 1.0, 0.0,', '         0.0, 0.0, 0.0, 1.0]', 'rate_hz: 200']
write(os.path.join(mav, 'imu0/sensor.yaml'), ident)
# Ground truth of B (the IMU) at 200 Hz, 4 rows.
gt_hdr = '#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]'
gt = [gt_hdr]
poses = []
for k in range(4):
    q = qmul(qaxis((0.1, -0.8, 0.55), 2.0 + 0.01*k), qaxis((0, 0, 1), 0.02*k))
    p = (0.8786 + 0.001*k, 2.1425 - 0.002*k, 0.9473 + 0.0005*k)
    poses.append((t0 + 10000000 + k*5000000, q, p))
    gt.append('%d,%.9f,%.9f,%.9f,%.12f,%.12f,%.12f,%.12f,0.2,-0.4,0.1,-0.002229,0.020700,0.076350,-0.012492,0.547666,0.069073' % ((t0 + 10000000 + k*5000000,) + p + q))
write(os.path.join(mav, 'state_groundtruth_estimate0/data.csv'), gt)
ident_gt = list(ident); ident_gt[1] = 'sensor_type: visual-inertial'; ident_gt[2] = 'comment: The nonlinear least-squares batch solution over the Vicon pose and IMU measurements including time offset estimation. The orientation is only accurate to within about 5 deg.'
ident_gt = ident_gt[:-1]
write(os.path.join(mav, 'state_groundtruth_estimate0/sensor.yaml'), ident_gt)
# Vicon markers S with T_BS: R_BS (S -> B) and t_BS (S origin in B).
q_BS = qaxis((0.3, 1.0, -0.2), 1.9)
R_BS = qmat(q_BS)
t_BS = (0.06901, -0.02781, -0.12395)
vic = ['#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []']
for (t, q, p) in poses:
    # C_sw = C_Bw R_BS; p_S = p_B - C_sw t_SB with t_SB = -R_BS^T t_BS, i.e. p_S = p_B + C_Bw t_BS.
    qs = qmul(q, q_BS)
    pS = [p[i] + mv(qmat(q), t_BS)[i] for i in range(3)]
    vic.append('%d,%.12f,%.12f,%.12f,%.12f,%.12f,%.12f,%.12f' % ((t,) + tuple(pS) + qs))
write(os.path.join(mav, 'vicon0/data.csv'), vic)
rows = ['  data: [%.12f, %.12f, %.12f, %.5f,' % (R_BS[0][0], R_BS[0][1], R_BS[0][2], t_BS[0]),
        '         %.12f, %.12f, %.12f, %.5f,' % (R_BS[1][0], R_BS[1][1], R_BS[1][2], t_BS[1]),
        '         %.12f, %.12f, %.12f, %.5f,' % (R_BS[2][0], R_BS[2][1], R_BS[2][2], t_BS[2]),
        '         0.0, 0.0, 0.0, 1.0]']
write(os.path.join(mav, 'vicon0/sensor.yaml'), ['%YAML:1.0', 'sensor_type: vicon', 'comment: Vicon pose sensor (a made-up T_BS for the tests)', '',
      '# Sensor extrinsics wrt. the body-frame.', 'T_BS:', '  cols: 4', '  rows: 4'] + rows)
write(os.path.join(mav, 'body.yaml'), ['%YAML:1.0', 'comment: Asctec Firefly MAV (a tiny made-up sequence for the tests)'])


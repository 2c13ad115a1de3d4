//! The reader against the serde decoder (the `cdr` crate): same values on every message
//! type in both byte orders, the same verdict on every truncation.

use proptest::prelude::*;

use super::*;
use crate::ros2::msgs::*;
use crate::ros2::{decode, encode};

/// `msg` as big-endian CDR.
fn encode_be<T: serde::Serialize>(msg: &T) -> Vec<u8> {
    cdr::serialize::<_, _, cdr::CdrBe>(msg, cdr::Infinite).unwrap()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn bits32(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn header(sec: i32, nanosec: u32, frame_id: String) -> Header {
    Header {
        stamp: Time { sec, nanosec },
        frame_id,
    }
}

fn vector3([x, y, z]: [f64; 3]) -> Vector3 {
    Vector3 { x, y, z }
}

/// What the reader gives for `payload`, in a form both decoders can be compared on.
type Read = Result<(i64, Vec<u64>, Vec<String>), String>;

fn read_imu(payload: &[u8]) -> Read {
    imu(payload).map(|m| {
        let mut v = m.orientation.to_vec();
        v.extend(m.angular_velocity);
        v.extend(m.linear_acceleration);
        v.push(f64::from(u8::from(m.orientation_known)));
        (m.stamp_ns, bits(&v), vec![])
    })
}

fn serde_imu(payload: &[u8]) -> Read {
    decode::<Imu>(payload).map(|m| {
        let q = m.orientation;
        let mut v = vec![q.x, q.y, q.z, q.w];
        for a in [m.angular_velocity, m.linear_acceleration] {
            v.extend([a.x, a.y, a.z]);
        }
        v.push(f64::from(u8::from(m.orientation_covariance[0] != -1.0)));
        (m.header.stamp.to_ns(), bits(&v), vec![])
    })
}

fn read_joints(payload: &[u8]) -> Read {
    joint_state(payload).map(|m| {
        let v = [m.velocity, m.effort].concat();
        let names = m.names.iter().map(|n| n.to_string()).collect();
        (m.stamp_ns, bits(&v), names)
    })
}

fn serde_joints(payload: &[u8]) -> Read {
    decode::<JointState>(payload).map(|m| {
        let v = [m.velocity, m.effort].concat();
        (m.header.stamp.to_ns(), bits(&v), m.name)
    })
}

fn read_odometry(payload: &[u8]) -> Read {
    odometry(payload).map(|m| (m.stamp_ns, bits(&[m.vx, m.wz]), vec![]))
}

fn serde_odometry(payload: &[u8]) -> Read {
    decode::<Odometry>(payload).map(|m| {
        let t = m.twist.twist;
        (
            m.header.stamp.to_ns(),
            bits(&[t.linear.x, t.angular.z]),
            vec![],
        )
    })
}

fn read_twist(payload: &[u8]) -> Read {
    twist_stamped(payload).map(|m| (m.stamp_ns, bits(&[m.vx, m.wz]), vec![]))
}

fn serde_twist(payload: &[u8]) -> Read {
    decode::<TwistStamped>(payload).map(|m| {
        let t = m.twist;
        (
            m.header.stamp.to_ns(),
            bits(&[t.linear.x, t.angular.z]),
            vec![],
        )
    })
}

fn spectrum_lists(lists: [&[f32]; 4]) -> Vec<u64> {
    lists
        .iter()
        .flat_map(|l| std::iter::once(l.len() as u64).chain(bits32(l).into_iter().map(u64::from)))
        .collect()
}

fn read_spectrum(payload: &[u8]) -> Read {
    spectrum(payload).map(|m| {
        let lists = [&m.wavelengths_nm[..], &m.values, &m.dark, &m.light];
        (m.stamp_ns, spectrum_lists(lists), vec![])
    })
}

fn serde_spectrum(payload: &[u8]) -> Read {
    decode::<Spectrum>(payload).map(|m| {
        let lists = [&m.wavelengths_nm[..], &m.values, &m.dark, &m.light];
        (m.header.stamp.to_ns(), spectrum_lists(lists), vec![])
    })
}

fn read_compressed(payload: &[u8]) -> Read {
    compressed_image(payload).map(|m| {
        let data = m.data.iter().map(|&b| u64::from(b)).collect();
        (m.stamp_ns, data, vec![m.format.to_string()])
    })
}

fn serde_compressed(payload: &[u8]) -> Read {
    decode::<CompressedImage>(payload).map(|m| {
        let data = m.data.iter().map(|&b| u64::from(b)).collect();
        (m.header.stamp.to_ns(), data, vec![m.format])
    })
}

fn read_image(payload: &[u8]) -> Read {
    image(payload).map(|m| {
        let (w, h, step) = m.size;
        let mut v = vec![u64::from(w), u64::from(h), u64::from(step)];
        v.extend(m.data.iter().map(|&b| u64::from(b)));
        (m.stamp_ns, v, vec![m.encoding.to_string()])
    })
}

fn serde_image(payload: &[u8]) -> Read {
    decode::<Image>(payload).map(|m| {
        let mut v = vec![u64::from(m.width), u64::from(m.height), u64::from(m.step)];
        v.extend(m.data.iter().map(|&b| u64::from(b)));
        (m.header.stamp.to_ns(), v, vec![m.encoding])
    })
}

/// Both byte orders of one message read alike by both decoders, and every prefix of
/// them refused by both or read alike.
fn agree(le: Vec<u8>, be: Vec<u8>, ours: fn(&[u8]) -> Read, theirs: fn(&[u8]) -> Read) {
    for payload in [le, be] {
        let expected = theirs(&payload);
        assert!(expected.is_ok(), "{expected:?}");
        assert_eq!(ours(&payload), expected);
        for cut in 0..payload.len() {
            let (a, b) = (ours(&payload[..cut]), theirs(&payload[..cut]));
            assert_eq!(a.is_ok(), b.is_ok(), "cut at {cut}: {a:?} against {b:?}");
            if let (Ok(a), Ok(b)) = (a, b) {
                assert_eq!(a, b, "cut at {cut}");
            }
        }
    }
}

fn both<T: serde::Serialize>(m: &T) -> (Vec<u8>, Vec<u8>) {
    (encode(m), encode_be(m))
}

fn values(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(prop_oneof![Just(-1.0), -1e6..1e6f64], n)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn imu_reads_as_serde_does(
        sec in any::<i32>(), ns in 0u32..1_000_000_000, frame in ".{0,9}", v in values(13)
    ) {
        let mut cov = [0.5; 9];
        cov[0] = v[12];
        let m = Imu {
            header: header(sec, ns, frame),
            orientation: Quaternion { x: v[0], y: v[1], z: v[2], w: v[3] },
            orientation_covariance: cov,
            angular_velocity: vector3([v[4], v[5], v[6]]),
            linear_acceleration: vector3([v[7], v[8], v[9]]),
            ..Default::default()
        };
        let (le, be) = both(&m);
        agree(le, be, read_imu, serde_imu);
    }

    #[test]
    fn joint_states_read_as_serde_does(
        sec in any::<i32>(), frame in ".{0,5}",
        names in prop::collection::vec("[a-z_]{0,7}", 0..4),
        position in prop::collection::vec(-10.0..10.0f64, 0..3),
        velocity in prop::collection::vec(-10.0..10.0f64, 0..4),
        effort in prop::collection::vec(-10.0..10.0f64, 0..4),
    ) {
        let m = JointState { header: header(sec, 7, frame), name: names, position, velocity, effort };
        let (le, be) = both(&m);
        agree(le, be, read_joints, serde_joints);
    }

    #[test]
    fn velocities_read_as_serde_does(
        sec in any::<i32>(), frame in ".{0,5}", child in ".{0,5}", v in values(6)
    ) {
        let twist = Twist { linear: vector3([v[0], v[1], v[2]]), angular: vector3([v[3], v[4], v[5]]) };
        let odometry = Odometry {
            header: header(sec, 1, frame.clone()),
            child_frame_id: child,
            twist: TwistWithCovariance { twist, covariance: Covariance6([0.25; 18], [0.5; 18]) },
            ..Default::default()
        };
        let (le, be) = both(&odometry);
        agree(le, be, read_odometry, serde_odometry);
        let stamped = TwistStamped { header: header(sec, 2, frame), twist };
        let (le, be) = both(&stamped);
        agree(le, be, read_twist, serde_twist);
    }

    #[test]
    fn spectra_read_as_serde_does(
        frame in ".{0,5}", n in 0usize..4, refs in any::<bool>(), seed in -100.0..100.0f32
    ) {
        let list = |k: f32| (0..n).map(|i| seed * k + i as f32).collect::<Vec<f32>>();
        let m = Spectrum {
            header: header(3, 4, frame),
            wavelengths_nm: list(1.0),
            values: list(2.0),
            dark: if refs { list(3.0) } else { vec![] },
            light: if refs { list(4.0) } else { vec![] },
        };
        let (le, be) = both(&m);
        agree(le, be, read_spectrum, serde_spectrum);
    }

    #[test]
    fn images_read_as_serde_does(
        frame in ".{0,5}", format in "[a-z/0-9]{0,6}", data in prop::collection::vec(any::<u8>(), 0..9),
        width in any::<u32>(), height in any::<u32>(), step in any::<u32>(), big in any::<u8>(),
    ) {
        let m = CompressedImage { header: header(5, 6, frame.clone()), format: format.clone(), data: data.clone() };
        let (le, be) = both(&m);
        agree(le, be, read_compressed, serde_compressed);
        let m = Image { header: header(5, 6, frame), height, width, encoding: format, is_bigendian: big, step, data };
        let (le, be) = both(&m);
        agree(le, be, read_image, serde_image);
    }
}

#[test]
fn a_corrupt_length_is_refused_without_allocating_it() {
    let mut payload = encode(&JointState {
        name: vec!["left".into()],
        ..Default::default()
    });
    // The name count follows the header: stamp (8), frame id length (4) and "\0" (1),
    // padded to 4.
    payload[4 + 16..4 + 20].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = joint_state(&payload).unwrap_err();
    assert!(e.contains("a sequence of 4294967295 values"), "{e}");
    // A string claiming 4 GiB.
    let mut payload = encode(&CompressedImage::default());
    payload[4 + 8..4 + 12].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(compressed_image(&payload)
        .unwrap_err()
        .starts_with("malformed CDR"));
}

#[test]
fn invalid_encapsulation_and_utf8_are_refused_by_both() {
    let mut payload = encode(&Imu::default());
    payload[1] = 7;
    assert!(decode::<Imu>(&payload).is_err());
    assert!(imu(&payload).unwrap_err().contains("encapsulation 0x07"));
    let mut payload = encode(&Imu {
        header: header(0, 0, "ab".into()),
        ..Default::default()
    });
    payload[4 + 12] = 0xff;
    assert!(decode::<Imu>(&payload).is_err());
    assert!(imu(&payload).unwrap_err().contains("utf-8"));
}

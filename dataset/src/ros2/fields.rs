//! The importer's CDR reader: the fields of each mapped message type read in place from
//! the payload, without building the message (no `String` per frame id or joint name, no
//! vector for fields the importer drops).
//!
//! Layout: OMG CDR (XCDR1) as ROS 2 writes it — a 4-byte encapsulation header whose
//! second byte says the byte order (0 or 2 big-endian, 1 or 3 little-endian), then the
//! fields in declaration order, each primitive aligned to its own size counted from the
//! end of that header; strings and sequences are a `u32` length then the elements (a
//! string's length counts its terminating NUL). It accepts exactly the payloads the serde
//! decoder ([`super::decode`], the `cdr` crate) accepts, and reads the same values: the
//! tests compare the two on every message type, both byte orders and every truncation.
//! Unlike that decoder it never allocates more than the payload holds, whatever length a
//! corrupt payload claims.

use super::msgs::Time;

/// A payload being read: the bytes after the encapsulation header and the read position.
struct Reader<'a> {
    body: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> Reader<'a> {
    /// Reads the encapsulation header of `payload`.
    fn new(payload: &'a [u8]) -> Result<Self, String> {
        let Some((head, body)) = payload.split_first_chunk::<4>() else {
            return Err(format!(
                "malformed CDR: {} bytes, shorter than the 4-byte encapsulation header",
                payload.len()
            ));
        };
        let little = match head[1] {
            0 | 2 => false,
            1 | 3 => true,
            other => {
                return Err(format!(
                    "malformed CDR: encapsulation {other:#04x}, expected CDR (0x00 to 0x03)"
                ))
            }
        };
        Ok(Reader {
            body,
            pos: 0,
            little,
        })
    }

    /// The next `n` bytes after padding to `align`; nothing is padded for `n = 0`, as
    /// an empty sequence reads no element.
    #[inline]
    fn take(&mut self, align: usize, n: usize) -> Result<&'a [u8], String> {
        if n == 0 {
            return Ok(&[]);
        }
        let start = self.pos.next_multiple_of(align);
        match start.checked_add(n).filter(|&end| end <= self.body.len()) {
            Some(end) => {
                self.pos = end;
                Ok(&self.body[start..end])
            }
            None => Err(format!(
                "malformed CDR: {n} bytes at offset {} run past the end of the {}-byte payload",
                start + 4,
                self.body.len() + 4
            )),
        }
    }

    /// A primitive of `N` bytes, aligned to `N`, as little-endian bytes.
    #[inline]
    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N, N)?);
        if !self.little {
            out.reverse();
        }
        Ok(out)
    }

    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1, 1)?[0])
    }

    fn u32(&mut self) -> Result<u32, String> {
        self.array().map(u32::from_le_bytes)
    }

    fn i32(&mut self) -> Result<i32, String> {
        self.array().map(i32::from_le_bytes)
    }

    /// `N` consecutive `float64` (a fixed-size array, or fields that follow each other).
    #[inline]
    fn f64s<const N: usize>(&mut self) -> Result<[f64; N], String> {
        let bytes = self.take(8, 8 * N)?;
        let mut out = [0.0; N];
        for (v, b) in out.iter_mut().zip(bytes.chunks_exact(8)) {
            let b: [u8; 8] = b.try_into().expect("chunks of 8 bytes");
            *v = if self.little {
                f64::from_le_bytes(b)
            } else {
                f64::from_be_bytes(b)
            };
        }
        Ok(out)
    }

    /// Skips `n` values of `size` bytes each, checking they are there.
    fn skip(&mut self, size: usize, n: usize) -> Result<(), String> {
        let len = n
            .checked_mul(size)
            .ok_or_else(|| format!("malformed CDR: a sequence of {n} values"))?;
        self.take(size, len).map(drop)
    }

    /// A sequence's length, refused when its `size`-byte elements cannot fit in what is
    /// left (so no corrupt length is ever allocated).
    fn seq_len(&mut self, size: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        let left = self.body.len() - self.pos;
        if n.saturating_mul(size) > left {
            return Err(format!(
                "malformed CDR: a sequence of {n} values at offset {} in {left} remaining bytes",
                self.pos + 4
            ));
        }
        Ok(n)
    }

    fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.seq_len(1)?;
        self.take(1, n)
    }

    /// A string: its bytes without the last (the NUL a writer ends it with), UTF-8.
    fn string(&mut self) -> Result<&'a str, String> {
        let bytes = self.bytes()?;
        let text = &bytes[..bytes.len().saturating_sub(1)];
        std::str::from_utf8(text).map_err(|e| format!("malformed CDR: string: {e}"))
    }

    fn strings(&mut self) -> Result<Vec<&'a str>, String> {
        let n = self.seq_len(4)?;
        (0..n).map(|_| self.string()).collect()
    }

    fn f64_seq(&mut self) -> Result<Vec<f64>, String> {
        let n = self.seq_len(8)?;
        (0..n).map(|_| self.f64s::<1>().map(|[v]| v)).collect()
    }

    fn skip_f64_seq(&mut self) -> Result<(), String> {
        let n = self.seq_len(8)?;
        self.skip(8, n)
    }

    fn f32_seq(&mut self) -> Result<Vec<f32>, String> {
        let n = self.seq_len(4)?;
        (0..n)
            .map(|_| self.array().map(f32::from_le_bytes))
            .collect()
    }

    /// `std_msgs/msg/Header`: the stamp in ns (the frame id is checked and dropped).
    fn header(&mut self) -> Result<i64, String> {
        let stamp = Time {
            sec: self.i32()?,
            nanosec: self.u32()?,
        };
        self.string()?;
        Ok(stamp.to_ns())
    }
}

/// What the importer keeps of a `sensor_msgs/msg/Imu`.
#[derive(Debug)]
pub(crate) struct ImuFields {
    /// Header stamp (ns).
    pub stamp_ns: i64,
    /// Orientation quaternion (x, y, z, w).
    pub orientation: [f64; 4],
    /// `orientation_covariance[0] != -1`: the orientation is known.
    pub orientation_known: bool,
    /// Angular velocity (rad/s).
    pub angular_velocity: [f64; 3],
    /// Linear acceleration (m/s²).
    pub linear_acceleration: [f64; 3],
}

/// Reads a `sensor_msgs/msg/Imu` payload.
pub(crate) fn imu(payload: &[u8]) -> Result<ImuFields, String> {
    let mut r = Reader::new(payload)?;
    let stamp_ns = r.header()?;
    // Orientation (4), its covariance (9), angular velocity (3), its covariance (9),
    // linear acceleration (3), its covariance (9): 37 float64 in a row.
    let v = r.f64s::<37>()?;
    Ok(ImuFields {
        stamp_ns,
        orientation: [v[0], v[1], v[2], v[3]],
        orientation_known: v[4] != -1.0,
        angular_velocity: [v[13], v[14], v[15]],
        linear_acceleration: [v[25], v[26], v[27]],
    })
}

/// What the importer keeps of a `sensor_msgs/msg/JointState`.
#[derive(Debug)]
pub(crate) struct JointFields<'a> {
    /// Header stamp (ns).
    pub stamp_ns: i64,
    /// Joint names.
    pub names: Vec<&'a str>,
    /// Velocities.
    pub velocity: Vec<f64>,
    /// Efforts.
    pub effort: Vec<f64>,
}

/// Reads a `sensor_msgs/msg/JointState` payload (positions are checked and dropped).
pub(crate) fn joint_state(payload: &[u8]) -> Result<JointFields<'_>, String> {
    let mut r = Reader::new(payload)?;
    let stamp_ns = r.header()?;
    let names = r.strings()?;
    r.skip_f64_seq()?;
    let velocity = r.f64_seq()?;
    let effort = r.f64_seq()?;
    Ok(JointFields {
        stamp_ns,
        names,
        velocity,
        effort,
    })
}

/// What the importer keeps of a velocity message: forward speed and yaw rate.
#[derive(Debug)]
pub(crate) struct TwistFields {
    /// Header stamp (ns).
    pub stamp_ns: i64,
    /// `twist.linear.x` (m/s).
    pub vx: f64,
    /// `twist.angular.z` (rad/s).
    pub wz: f64,
}

/// `geometry_msgs/msg/Twist`: linear x and angular z.
fn twist(r: &mut Reader) -> Result<(f64, f64), String> {
    let linear = r.f64s::<3>()?;
    let angular = r.f64s::<3>()?;
    Ok((linear[0], angular[2]))
}

/// Reads a `nav_msgs/msg/Odometry` payload.
pub(crate) fn odometry(payload: &[u8]) -> Result<TwistFields, String> {
    let mut r = Reader::new(payload)?;
    let stamp_ns = r.header()?;
    r.string()?;
    // Pose (position, orientation) and its 6×6 covariance.
    r.skip(8, 3 + 4 + 36)?;
    let (vx, wz) = twist(&mut r)?;
    r.skip(8, 36)?;
    Ok(TwistFields { stamp_ns, vx, wz })
}

/// Reads a `geometry_msgs/msg/TwistStamped` payload.
pub(crate) fn twist_stamped(payload: &[u8]) -> Result<TwistFields, String> {
    let mut r = Reader::new(payload)?;
    let stamp_ns = r.header()?;
    let (vx, wz) = twist(&mut r)?;
    Ok(TwistFields { stamp_ns, vx, wz })
}

/// What the importer keeps of a `terrabench_msgs/msg/Spectrum`: all of it.
#[derive(Debug)]
pub(crate) struct SpectrumFields {
    /// Header stamp (ns).
    pub stamp_ns: i64,
    /// Wavelengths (nm).
    pub wavelengths_nm: Vec<f32>,
    /// Values.
    pub values: Vec<f32>,
    /// Dark reference, or empty.
    pub dark: Vec<f32>,
    /// Light reference, or empty.
    pub light: Vec<f32>,
}

/// Reads a `terrabench_msgs/msg/Spectrum` payload.
pub(crate) fn spectrum(payload: &[u8]) -> Result<SpectrumFields, String> {
    let mut r = Reader::new(payload)?;
    Ok(SpectrumFields {
        stamp_ns: r.header()?,
        wavelengths_nm: r.f32_seq()?,
        values: r.f32_seq()?,
        dark: r.f32_seq()?,
        light: r.f32_seq()?,
    })
}

/// What the importer keeps of a `sensor_msgs/msg/CompressedImage`, borrowed from the
/// payload.
#[derive(Debug)]
pub(crate) struct CompressedImageFields<'a> {
    /// Header stamp (ns).
    pub stamp_ns: i64,
    /// `jpeg` or `png`.
    pub format: &'a str,
    /// Encoded image.
    pub data: &'a [u8],
}

/// Reads a `sensor_msgs/msg/CompressedImage` payload.
pub(crate) fn compressed_image(payload: &[u8]) -> Result<CompressedImageFields<'_>, String> {
    let mut r = Reader::new(payload)?;
    Ok(CompressedImageFields {
        stamp_ns: r.header()?,
        format: r.string()?,
        data: r.bytes()?,
    })
}

/// What the importer keeps of a `sensor_msgs/msg/Image`, borrowed from the payload.
#[derive(Debug)]
pub(crate) struct ImageFields<'a> {
    /// Header stamp (ns).
    pub stamp_ns: i64,
    /// Columns, rows and bytes per row.
    pub size: (u32, u32, u32),
    /// Pixel encoding.
    pub encoding: &'a str,
    /// Pixels.
    pub data: &'a [u8],
}

/// Reads a `sensor_msgs/msg/Image` payload.
pub(crate) fn image(payload: &[u8]) -> Result<ImageFields<'_>, String> {
    let mut r = Reader::new(payload)?;
    let stamp_ns = r.header()?;
    let height = r.u32()?;
    let width = r.u32()?;
    let encoding = r.string()?;
    r.u8()?;
    let step = r.u32()?;
    Ok(ImageFields {
        stamp_ns,
        size: (width, height, step),
        encoding,
        data: r.bytes()?,
    })
}

#[cfg(test)]
mod tests;

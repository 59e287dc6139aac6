//! The sanity frames of issue 6: every `report/frames/*.png`, grouped by scene, lavapipe first
//! and then the H100 (and any other device prefix), with the animated previews linked.
//!
//! File names: `DEVICE-SCENE-stepK.png` (a frame at step K), `DEVICE-SCENE.png` (a frame
//! without a step in its name), `preview-SCENE.png` or `DEVICE-preview-SCENE.png` (an animated
//! preview). A PNG with an `acTL` chunk is an animation whatever its name. Frames are inputs of
//! the report, like the data: the README lists what the directory holds.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

/// The frames directory under the report directory; links in README.md are relative to it.
pub const DIR: &str = "frames";

#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// File name in `frames/`.
    pub file: String,
    /// The device prefix (`lavapipe`, `h100`), if the name has one.
    pub device: Option<String>,
    pub scene: String,
    pub step: Option<u64>,
    pub preview: bool,
    /// Image size and, for an APNG, its number of frames.
    pub size: Option<(u32, u32)>,
    pub animation_frames: Option<u32>,
}

/// Width and height from the IHDR chunk, and the frame count of an `acTL` chunk (APNG).
pub fn png_info(bytes: &[u8]) -> (Option<(u32, u32)>, Option<u32>) {
    const SIG: &[u8] = b"\x89PNG\r\n\x1a\n";
    if bytes.len() < 24 || &bytes[..8] != SIG || &bytes[12..16] != b"IHDR" {
        return (None, None);
    }
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let size = Some((be(&bytes[16..20]), be(&bytes[20..24])));
    let mut at = 8;
    while at + 8 <= bytes.len() {
        let len = be(&bytes[at..at + 4]) as usize;
        let kind = &bytes[at + 4..at + 8];
        if kind == b"acTL" && at + 12 <= bytes.len() {
            return (size, Some(be(&bytes[at + 8..at + 12])));
        }
        if kind == b"IDAT" || kind == b"IEND" {
            break;
        }
        at = at.saturating_add(12).saturating_add(len);
    }
    (size, None)
}

/// Device, scene, step and preview flag from a file stem.
pub fn parse_name(stem: &str) -> (Option<String>, String, Option<u64>, bool) {
    if let Some(scene) = stem.strip_prefix("preview-") {
        return (None, scene.to_string(), None, true);
    }
    let (device, rest) = match stem.split_once('-') {
        Some((d, r)) if !d.is_empty() && !r.is_empty() => (Some(d.to_string()), r),
        _ => (None, stem),
    };
    if let Some(scene) = rest.strip_prefix("preview-") {
        return (device, scene.to_string(), None, true);
    }
    if let Some((scene, k)) = rest.rsplit_once("-step") {
        if let Ok(k) = k.parse::<u64>() {
            return (device, scene.to_string(), Some(k), false);
        }
    }
    (device, rest.to_string(), None, false)
}

/// Every `*.png` directly in `dir`, sorted by name. A missing directory holds none.
pub fn scan(dir: &Path) -> Result<Vec<Frame>> {
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if !path.is_file() || path.extension().is_none_or(|e| e != "png") {
            continue;
        }
        let Some(file) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            continue;
        };
        let stem = file.strip_suffix(".png").unwrap_or(&file).to_string();
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let (size, animation_frames) = png_info(&bytes);
        let (device, scene, step, preview) = parse_name(&stem);
        out.push(Frame {
            file,
            device,
            scene,
            step,
            preview: preview || animation_frames.is_some_and(|n| n > 1),
            size,
            animation_frames,
        });
    }
    out.sort_by(|a, b| a.file.cmp(&b.file));
    Ok(out)
}

/// The assignment's scenes first, in the README's order, then the others by name.
fn scene_order(scene: &str) -> (usize, String) {
    const KNOWN: [&str; 5] = ["default", "bounce", "collide", "plan", "huge"];
    (
        KNOWN
            .iter()
            .position(|k| *k == scene)
            .unwrap_or(KNOWN.len()),
        scene.to_string(),
    )
}

fn device_order(d: Option<&str>) -> (usize, String) {
    match d {
        Some("lavapipe") => (0, String::new()),
        Some("h100") => (1, String::new()),
        Some(other) => (2, other.to_string()),
        None => (3, String::new()),
    }
}

fn device_name(d: Option<&str>) -> String {
    match d {
        Some("lavapipe") => "lavapipe".into(),
        Some("h100") => "H100".into(),
        Some(other) => format!("`{other}`"),
        None => "device not named".into(),
    }
}

/// A link target for a file name (spaces and parentheses escaped).
fn href(file: &str) -> String {
    format!(
        "{DIR}/{}",
        file.replace('%', "%25")
            .replace(' ', "%20")
            .replace('(', "%28")
            .replace(')', "%29")
    )
}

fn size_text(f: &Frame) -> String {
    match f.size {
        Some((w, h)) => format!("{w} × {h}"),
        None => "size unknown".into(),
    }
}

pub fn write_section(s: &mut String, frames: &[Frame]) {
    s.push_str("## Sanity frames\n\n");
    if frames.is_empty() {
        s.push_str(
            "No frames yet: `report/frames/` holds no PNG. `atoms-bench render SCENE --out \
             report/frames/DEVICE-SCENE-stepK.png` writes one.\n\n",
        );
        return;
    }
    let stills = frames.iter().filter(|f| !f.preview).count();
    let previews = frames.len() - stills;
    let mut devices: Vec<Option<&str>> = frames.iter().map(|f| f.device.as_deref()).collect();
    devices.sort_by_key(|d| device_order(*d));
    devices.dedup();
    let _ = writeln!(
        s,
        "Frames rendered offscreen by atoms-bench (`render`, `run --frames`, `run --preview`), \
         in [`frames/`](frames/): {stills} still frame(s) and {previews} animated preview(s), \
         from {}. {}\n",
        devices
            .iter()
            .filter(|d| d.is_some())
            .map(|d| device_name(*d))
            .collect::<Vec<_>>()
            .join(", "),
        if frames.iter().any(|f| f.device.as_deref() == Some("h100")) {
            "H100 frames are shown where the device run made them."
        } else {
            "There are no H100 frames (`h100-*.png`) yet."
        }
    );
    let mut scenes: Vec<&str> = frames.iter().map(|f| f.scene.as_str()).collect();
    scenes.sort_by_key(|x| scene_order(x));
    scenes.dedup();
    for scene in scenes {
        let _ = writeln!(s, "### `{scene}`\n");
        let mine: Vec<&Frame> = frames.iter().filter(|f| f.scene == scene).collect();
        let mut devs: Vec<Option<&str>> = mine
            .iter()
            .filter(|f| !f.preview)
            .map(|f| f.device.as_deref())
            .collect();
        devs.sort_by_key(|d| device_order(*d));
        devs.dedup();
        for d in devs {
            let mut stills: Vec<&&Frame> = mine
                .iter()
                .filter(|f| !f.preview && f.device.as_deref() == d)
                .collect();
            stills.sort_by(|a, b| a.step.cmp(&b.step).then_with(|| a.file.cmp(&b.file)));
            let what: Vec<String> = stills
                .iter()
                .map(|f| match f.step {
                    Some(k) => format!("step {k}"),
                    None => format!("`{}`", f.file),
                })
                .collect();
            let _ = writeln!(
                s,
                "**{}**: {} ({}).\n",
                device_name(d),
                what.join(", "),
                size_text(stills[0])
            );
            let imgs: Vec<String> = stills
                .iter()
                .map(|f| {
                    let alt = match f.step {
                        Some(k) => format!("{}, {scene}, step {k}", device_name(d)),
                        None => format!("{}, {scene}", device_name(d)),
                    };
                    format!("![{}]({})", alt.replace('`', ""), href(&f.file))
                })
                .collect();
            let _ = writeln!(s, "{}\n", imgs.join(" "));
        }
        for p in mine.iter().filter(|f| f.preview) {
            let frames = p
                .animation_frames
                .map(|n| format!("APNG, {n} frames, "))
                .unwrap_or_default();
            let by = p
                .device
                .as_deref()
                .map(|d| format!(" ({})", device_name(Some(d))))
                .unwrap_or_default();
            let _ = writeln!(
                s,
                "Animated preview{by} ({frames}{}): [`{}`]({})\n\n![animated preview of {scene}]({})\n",
                size_text(p),
                p.file,
                href(&p.file),
                href(&p.file)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(
            parse_name("lavapipe-bounce-step60"),
            (Some("lavapipe".into()), "bounce".into(), Some(60), false)
        );
        assert_eq!(
            parse_name("preview-plan"),
            (None, "plan".into(), None, true)
        );
        assert_eq!(
            parse_name("h100-gas-1m-points"),
            (Some("h100".into()), "gas-1m-points".into(), None, false)
        );
        assert_eq!(
            parse_name("h100-preview-collide"),
            (Some("h100".into()), "collide".into(), None, true)
        );
    }

    #[test]
    fn png_headers() {
        let mut b = b"\x89PNG\r\n\x1a\n".to_vec();
        b.extend_from_slice(&13u32.to_be_bytes());
        b.extend_from_slice(b"IHDR");
        b.extend_from_slice(&480u32.to_be_bytes());
        b.extend_from_slice(&360u32.to_be_bytes());
        b.extend_from_slice(&[8, 6, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(png_info(&b), (Some((480, 360)), None));
        b.extend_from_slice(&8u32.to_be_bytes());
        b.extend_from_slice(b"acTL");
        b.extend_from_slice(&31u32.to_be_bytes());
        b.extend_from_slice(&[0; 8]);
        assert_eq!(png_info(&b), (Some((480, 360)), Some(31)));
        assert_eq!(png_info(b"nope"), (None, None));
    }
}

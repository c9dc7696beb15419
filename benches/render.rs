//! Headless rendering throughput on this machine's OpenGL (Mesa's llvmpipe software rasteriser
//! on the CPU, through EGL): one frame of the crate scene from the `front` camera (scene update,
//! render, read-back and row flip) at 640×480 and 1280×720, with the fast settings (no
//! anti-aliasing, no shadows) and with the model's own (4× MSAA, 4096² shadow map); then the
//! cost per frame of encoding H.264 through ffmpeg and of a PNG still. Prints the medians as
//! frames per second.

mod common;

use std::time::{Duration, Instant};

use common::{Harness, Settings};
use simple_bimanual::io::video::{self, VideoWriter};
use simple_bimanual::mujoco::render::{Camera, EglContext, Frame, FreeCamera, Quality, Renderer};
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::scene::SceneParams;

const SIZES: [(u32, u32); 2] = [(640, 480), (1280, 720)];
/// Frames per encode run: ffmpeg's start-up and the end of the stream are included, spread over
/// a second of 30 fps video. Each frame is a different view of the scene.
const ENCODE_FRAMES: u32 = 30;

fn quality_name(q: Quality) -> &'static str {
    if q == Quality::FAST {
        "fast"
    } else {
        "model"
    }
}

fn main() {
    let mut bench = Harness::new("render");
    let settings = Settings::default()
        .samples(10)
        .warm_up(Duration::from_secs(2))
        .measure(Duration::from_secs(8));
    let ctx = EglContext::new().expect("headless OpenGL (./scripts/setup installs it)");
    let model = Model::from_xml_str(&SceneParams::crate_scene().to_mjcf()).unwrap();
    let mut data = Data::new(&model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    data.forward().unwrap();
    let camera = Camera::Fixed(model.camera("front").unwrap());

    // Per size, a second of video to encode: the free camera orbiting by 2° a frame, so that
    // the encoder sees motion in every frame (a repeated frame would be nearly free).
    let mut clips: Vec<Vec<Frame>> = Vec::new();
    for quality in [Quality::FAST, Quality::of_model(&model)] {
        for (w, h) in SIZES {
            let mut r = Renderer::with_quality(&ctx, &model, w, h, quality).unwrap();
            if clips.len() < SIZES.len() {
                eprintln!("{}", r.gl_info());
                let mut orbit = FreeCamera::of_model(&model);
                let clip = (0..ENCODE_FRAMES)
                    .map(|i| {
                        orbit.azimuth_deg = 150.0 + 2.0 * f64::from(i);
                        r.render(&data, &Camera::Free(orbit)).unwrap()
                    })
                    .collect();
                clips.push(clip);
            }
            let id = format!("frame_{}/{w}x{h}", quality_name(quality));
            bench.iter(&id, settings, || r.render(&data, &camera).unwrap());
        }
    }
    let dir = std::env::temp_dir().join(format!("simple-render-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for clip in &clips {
        let (w, h) = (clip[0].width, clip[0].height);
        let path = dir.join("bench.mp4");
        // Per frame: the time of a whole encode divided by its frames.
        bench.custom(&format!("encode_frame/{w}x{h}"), settings, |iters| {
            let mut total = Duration::ZERO;
            let runs = iters.div_ceil(u64::from(ENCODE_FRAMES));
            for _ in 0..runs {
                let t0 = Instant::now();
                let mut v = VideoWriter::create(&path, w, h, 30).unwrap();
                for frame in clip {
                    v.write_frame(frame).unwrap();
                }
                v.finish().unwrap();
                total += t0.elapsed();
            }
            total.mul_f64(iters as f64 / (runs * u64::from(ENCODE_FRAMES)) as f64)
        });
        bench.iter(&format!("png_frame/{w}x{h}"), settings, || {
            video::png_bytes(&clip[0]).unwrap()
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
    if !bench.measuring() {
        return;
    }
    println!("\nmedians, frames per second (scene update + render + read-back):");
    for name in ["frame_fast", "frame_model", "encode_frame", "png_frame"] {
        let row: Vec<String> = SIZES
            .iter()
            .map(|(w, h)| {
                bench
                    .median_ns(&format!("{name}/{w}x{h}"))
                    .map_or_else(|| "-".to_owned(), |ns| format!("{w}x{h}: {:.1}", 1e9 / ns))
            })
            .collect();
        println!("  {name:<13} {}", row.join("   "));
    }
    if let (Some(fast), Some(fine)) = (
        bench.median_ns("frame_fast/640x480"),
        bench.median_ns("frame_model/640x480"),
    ) {
        println!(
            "  the model's quality costs {:.1}× the fast settings at 640x480",
            fine / fast
        );
    }
}

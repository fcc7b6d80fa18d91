//! `litmus gallery`: every figure of the lecture as a sheet of the right size, an index that
//! references only files that exist, and pictures that show what they claim.

use crate::common;

use std::collections::BTreeSet;

use litmus::gallery::{CELL_H, CELL_W, CLIP_FILE, CLIP_FRAMES, sheets};
use litmus::pixels::Rgba8;

fn distinct_colors(img: &Rgba8, x0: u32, y0: u32) -> usize {
    let mut set = BTreeSet::new();
    for y in y0..y0 + CELL_H {
        for x in x0..x0 + CELL_W {
            set.insert(img.get(x, y));
        }
    }
    set.len()
}

#[test]
fn the_gallery_has_every_figure_and_an_index_of_existing_files() {
    for backend in ["gpu", "cpu"] {
        let dir = common::temp_dir("gallery");
        let o = crate::common::litmus()
            .args(["gallery", "--out", "g", "--backend", backend])
            .current_dir(&dir)
            .env("LITMUS_VALIDATE", "1")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let g = dir.join("g");
        let html = std::fs::read_to_string(g.join("index.html")).unwrap();
        let srcs: Vec<&str> = html
            .split("src=\"")
            .skip(1)
            .map(|p| p.split('"').next().unwrap())
            .collect();
        let all = sheets();
        assert_eq!(srcs.len(), all.len() + 1, "the sheets and the clip");
        assert_eq!(all.len(), 7, "the lecture's seven figures");
        assert_eq!(srcs[3], CLIP_FILE, "the clip follows the shininess sheet");
        let sheet_srcs: Vec<&&str> = srcs.iter().filter(|s| **s != CLIP_FILE).collect();
        for (sheet, src) in all.iter().zip(sheet_srcs) {
            assert_eq!(*src, sheet.file);
            let img = Rgba8::read_png(&g.join(src)).unwrap_or_else(|e| panic!("{src}: {e}"));
            assert_eq!((img.width, img.height), sheet.size(), "{src}");
            assert!(html.contains(sheet.caption), "{src}: caption missing");
        }
        let mut files: Vec<String> = std::fs::read_dir(&g)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        let mut expected: Vec<String> = all.iter().map(|s| s.file.to_string()).collect();
        expected.push("index.html".into());
        expected.push(CLIP_FILE.into());
        expected.sort();
        assert_eq!(files, expected, "{backend}: nothing else written");

        // The 3x3 comparison: flat has fewer distinct colors than Phong on the same mesh.
        let cmp = &all[1];
        let img = Rgba8::read_png(&g.join(cmp.file)).unwrap();
        for row in 0..3 {
            let (fx, fy) = cmp.cell_origin(row * 3);
            let (px, py) = cmp.cell_origin(row * 3 + 2);
            let (flat, phong) = (distinct_colors(&img, fx, fy), distinct_colors(&img, px, py));
            assert!(
                flat < phong,
                "{backend} row {row}: flat {flat} colors, phong {phong}"
            );
            assert!(
                cmp.cells[row * 3].0.starts_with("flat")
                    && cmp.cells[row * 3 + 2].0.starts_with("phong")
            );
        }
        // The clip: S rises from 1 to 128 and falls back, so frame f and frame 48 - f are the
        // same picture and the highlight (near-white pixels, below the label) shrinks to the
        // middle frame.
        let clip = common::apng_frames(&g.join(CLIP_FILE));
        assert_eq!(clip.len(), CLIP_FRAMES as usize);
        assert!(clip.iter().all(|f| (f.width, f.height) == (CELL_W, CELL_H)));
        let half = CLIP_FRAMES as usize / 2;
        for f in 1..half {
            assert!(
                clip[f].pixels == clip[2 * half - f].pixels,
                "{backend}: frame {f}"
            );
        }
        let highlight = |img: &Rgba8| {
            common::pixels(img)
                .filter(|&(_, y, p)| y >= 20 && p[0] > 200 && p[1] > 200 && p[2] > 200)
                .count()
        };
        let sizes: Vec<usize> = clip[..=half].iter().map(highlight).collect();
        assert!(
            sizes.windows(2).all(|w| w[0] > w[1]) && sizes[half] > 0,
            "{backend}: highlight sizes {sizes:?}"
        );
        // Without light simulation the model is one flat color (plus the background).
        let (x, y) = all[0].cell_origin(0);
        let img = Rgba8::read_png(&g.join(all[0].file)).unwrap();
        assert_eq!(distinct_colors(&img, x, y), 2, "{backend}: unlit cell");
    }
}

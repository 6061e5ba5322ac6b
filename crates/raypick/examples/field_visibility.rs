//! Game-AI visibility on a 2D grid: which cells a guard sees
//! (`Grid2::visibility_from`), printed as a map: `#` wall, `G` the guard,
//! `.` seen, ` ` hidden. `cargo run -p raypick --example field_visibility`

use raypick::field::{Grid2, Lattice2};
use raypick::glam::Vec3;

const MAP: [&str; 12] = [
    "########################",
    "#......................#",
    "#...####.......#.......#",
    "#......#.......#...##..#",
    "#......#..G....#.......#",
    "#..............#####...#",
    "#...##.................#",
    "#...##......###........#",
    "#...........#..........#",
    "#.......#...#....#.....#",
    "#.......#........#.....#",
    "########################",
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (w, h) = (MAP[0].len() as u32, MAP.len() as u32);
    // Row r of MAP is z = r, column c is x = c.
    let cells = MAP
        .iter()
        .flat_map(|row| row.bytes().map(|b| b == b'#'))
        .collect();
    let grid = Grid2::from_cells(Lattice2::new([0.0, 0.0], [1.0, 1.0], [w, h])?, cells)?;
    let (gx, gz) = MAP
        .iter()
        .enumerate()
        .find_map(|(z, row)| row.find('G').map(|x| (x, z)))
        .expect("a guard on the map");
    let seen = grid.visibility_from(Vec3::new(gx as f32 + 0.5, 0.0, gz as f32 + 0.5));
    for (z, row) in MAP.iter().enumerate() {
        let line: String = row
            .bytes()
            .enumerate()
            .map(|(x, b)| match (b, seen.is_visible([x as u32, z as u32])) {
                (b'G', _) => 'G',
                (b'#', true) => '#',
                (b'#', false) => '+',
                (_, true) => '.',
                (_, false) => ' ',
            })
            .collect();
        println!("{line}");
    }
    println!(
        "{} of {} cells seen ('+': a wall out of sight)",
        seen.count(),
        w * h
    );
    Ok(())
}

//! No heap allocation in the solver's time loop: a counting global allocator (all threads,
//! the solver team's included) around explicit steps of the mill problem, once the loop is
//! warm (the threads started, the buffers sized). A test without libtest's harness
//! (`harness = false`): the harness's own threads allocate when they print, for instance
//! its notice that a test has run for over 60 seconds, which a loaded machine reaches.

use breakage_driver::mill::material::Vumat;
use breakage_driver::mill::run::problem;
use breakage_driver::mill::scene::MillScene;
use explicit_fe::Solver;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    // `--list` answered as libtest answers it, for runners that list first (cargo nextest).
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--list") {
        if !args.iter().any(|a| a == "--ignored") {
            println!("explicit_steps_do_not_allocate: test");
        }
        return;
    }
    // A name filter (`cargo test -p breakage-driver some_test`) that does not match skips it.
    let name = "explicit_steps_do_not_allocate";
    let filters: Vec<&String> = args[1..].iter().filter(|a| !a.starts_with('-')).collect();
    if !filters.is_empty() && !filters.iter().any(|f| name.contains(f.as_str())) {
        return;
    }
    explicit_steps_do_not_allocate();
    println!("test {name} ... ok");
}

fn explicit_steps_do_not_allocate() {
    let mut scene = MillScene::builtin_default();
    scene.set("mesh.across", "4").unwrap();
    scene.set("mesh.along", "32").unwrap();
    let v = Vumat::builtin();
    let hooks = breakage_driver::mill::run::hooks(&scene);
    let p = problem(&scene, &v, &hooks).unwrap();
    // The default scene's continuous feed: rows born again on top, in the loop.
    let mut feed = breakage_driver::mill::run::inflow(&scene, &p.mesh).expect("inflow");
    let mut s = Solver::new(p).unwrap();
    let mut left = 0.0;
    // Warm up (the first steps), then into the nip, where contact, crushing, freezing and
    // births all happen, with the solver's team of threads at work.
    let (n, steps0, births0) = {
        let mut step = |s: &mut Solver<'_>, feed: &mut explicit_fe::ColumnInflow| {
            s.step().unwrap();
            feed.cycle(s, |s, e| left += s.element_mass(e)).unwrap();
        };
        while s.time < 0.06 {
            step(&mut s, &mut feed);
        }
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let (steps0, births0) = (s.steps, feed.births);
        while s.time < 0.09 {
            step(&mut s, &mut feed);
        }
        (
            ALLOCATIONS.load(Ordering::Relaxed) - before,
            steps0,
            births0,
        )
    };
    assert!(s.steps - steps0 > 1000);
    assert!(s.touching() > 0 && left > 0.0);
    assert!(
        feed.births > births0 + 10,
        "{} births",
        feed.births - births0
    );
    assert_eq!(n, 0, "{n} allocations in {} steps", s.steps - steps0);
}

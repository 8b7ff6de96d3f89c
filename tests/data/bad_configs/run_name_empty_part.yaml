# expect: :4: run_name: must be a folder under out_dir: every '/'-separated part a folder name, not ''
env: CartPole-v1
budget: {episodes: 10}
run_name: "runs//{seed}"

-- perception: one row per observer (a connected player: side, unum) per show (cycle, stopped) per other object (the ball, every other player, both goals): what the observer could sense, in its own frame.
{#- Frame: the observer's team attacks +x. For a right-side observer every position and velocity is negated (a
    rotation by 180 degrees), so distances and directions relative to the face are the same as in the global frame.
    Rules from docs/ROBOCUP.md "The visual sensor"; limits from [perception] of the domain file.
    `visible` is the geometry alone; `seen` adds that a visual reached the observer at this show (see_event).
    Identity is the server's draw (rcssserver VisualSenderPlayerV1 / V18 calcNoTeamProb, calcNoUnumProb) on the
    reported (quantised) distance d': P(no team) = (d' - team_far) / (team_too_far - team_far), P(no unum) likewise,
    clamped to [0, 1]; from protocol perception.player_type_lengths_from on the lengths are the observer's player
    type's (player_type lines), before that the identity_fade constants. Between the far and too-far lengths the
    outcome is a deterministic draw: u = hash(see.seed, log, show, observer, object, 'team' or 'unum') / 2^64, and
    the identity is known when u >= P (so the share of known identities is the server's probability, and every run
    gives the same rows). The unum is drawn only when the team is known, as the server does. Velocity is reported
    for a player whose unum is known and for the ball with P(no velocity) on ball_vel_far/too_far, in high quality.
    From protocol 18 the distance is quantised around the focus point (fp DIST DIR, relative to the face) when the
    rcg carries a non-zero one: d' = Q(d - ((f - Q'(f)) + (d - Q'(d))) / 2, 0.1), f the object's distance to it. #}
{%- import 'macros/perception.sql' as perception %}
with

agent_state as not materialized (select * from {{ ref('agent_state') }}),
env_state as not materialized (select * from {{ ref('env_state') }}),
log as not materialized (select * from {{ ref('log') }}),
player_type as not materialized (select * from {{ ref('player_type') }}),
see_event as not materialized (select * from {{ ref('see_event') }}),

{{ perception.chain(domain) }},

final as (select * from perceived)

select * from final

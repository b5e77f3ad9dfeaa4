apiVersion: v2
name: msk-opt
description: Predictive jump simulation (Anderson & Pandy 1999) - API, coordinator and Celery simulation workers
type: application
version: 0.1.0
appVersion: "0.1.0"
keywords: [musculoskeletal, simulation, celery, mujoco]
